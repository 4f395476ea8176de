# A detector's box in one image: class, score and pixel corners (u right, v down).
string cls
float64 score
float64 u_min_px
float64 v_min_px
float64 u_max_px
float64 v_max_px
# 'cine' or 'perception'.
string camera
