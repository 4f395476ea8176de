"""ROS 1 ``.bag`` export of a recording (rosbags' converter, headers get ROS 1's seq field)."""

from __future__ import annotations

from pathlib import Path

from rosbags.convert import ConverterError, convert

from runtime.bag.errors import BagError


def export_ros1(src: str | Path, dst: str | Path) -> Path:
    """Write the ROS 2 bag ``src`` as the ROS 1 bag ``dst`` (must end in .bag); returns ``dst``."""
    src, dst = Path(src), Path(dst)
    if dst.suffix != '.bag':
        msg = f'{dst}: a ROS 1 bag must be named *.bag'
        raise BagError(msg)
    if dst.exists():
        msg = f'{dst}: exists already, not overwriting'
        raise BagError(msg)
    try:
        convert(srcs=[src], dst=dst, dst_storage='mcap', dst_version=9, compress=None, compress_mode='file',
                default_typestore=None, typestore=None, exclude_topics=[], include_topics=[], exclude_msgtypes=[],
                include_msgtypes=[])
    except ConverterError as err:
        msg = f'{src}: ROS 1 export failed: {err}'
        raise BagError(msg) from None
    return dst
