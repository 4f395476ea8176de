"""shotlang: the shot language (load, check, compile)."""
