"""The rosbags typestore: ROS 2 Humble, shotlang_msgs from ``msg/`` and foxglove image annotations."""

from __future__ import annotations

from functools import cache
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from runtime.bag.errors import BagError

#: The ROS package of the custom types, whose definitions live in the repository's ``msg/``.
PACKAGE = 'shotlang_msgs'

#: Where the ``.msg`` files are: the repository's top-level ``msg/`` directory.
MSG_DIR = Path(__file__).resolve().parents[2] / 'msg'

#: foxglove_msgs (ROS 2 flavour of foxglove's schemas) needed for ImageAnnotations.
FOXGLOVE_MSGS: dict[str, str] = {
    'Point2': 'float64 x\nfloat64 y\n',
    'Color': 'float64 r\nfloat64 g\nfloat64 b\nfloat64 a\n',
    'CircleAnnotation': (
        'builtin_interfaces/Time timestamp\n'
        'foxglove_msgs/Point2 position\n'
        'float64 diameter\n'
        'float64 thickness\n'
        'foxglove_msgs/Color fill_color\n'
        'foxglove_msgs/Color outline_color\n'
    ),
    'PointsAnnotation': (
        'uint8 UNKNOWN=0\n'
        'uint8 POINTS=1\n'
        'uint8 LINE_LOOP=2\n'
        'uint8 LINE_STRIP=3\n'
        'uint8 LINE_LIST=4\n'
        'builtin_interfaces/Time timestamp\n'
        'uint8 type\n'
        'foxglove_msgs/Point2[] points\n'
        'foxglove_msgs/Color outline_color\n'
        'foxglove_msgs/Color[] outline_colors\n'
        'foxglove_msgs/Color fill_color\n'
        'float64 thickness\n'
    ),
    'TextAnnotation': (
        'builtin_interfaces/Time timestamp\n'
        'foxglove_msgs/Point2 position\n'
        'string text\n'
        'float64 font_size\n'
        'foxglove_msgs/Color text_color\n'
        'foxglove_msgs/Color background_color\n'
    ),
    'ImageAnnotations': (
        'foxglove_msgs/CircleAnnotation[] circles\n'
        'foxglove_msgs/PointsAnnotation[] points\n'
        'foxglove_msgs/TextAnnotation[] texts\n'
    ),
}


def custom_msg_files(msg_dir: Path = MSG_DIR) -> dict[str, Path]:
    """The ``.msg`` files of shotlang_msgs by full type name (``shotlang_msgs/msg/LensState``)."""
    if not msg_dir.is_dir():
        msg = f'{msg_dir}: message definitions directory not found (needed for shotlang_msgs)'
        raise BagError(msg)
    return {f'{PACKAGE}/msg/{p.stem}': p for p in sorted(msg_dir.glob('*.msg'))}


@cache
def typestore() -> Typestore:
    """ROS 2 Humble types plus shotlang_msgs and foxglove_msgs, registered from their .msg text."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {}
    for name, path in custom_msg_files().items():
        types.update(get_types_from_msg(path.read_text(encoding='utf-8'), name))
    for name, text in FOXGLOVE_MSGS.items():
        types.update(get_types_from_msg(text, f'foxglove_msgs/msg/{name}'))
    store.register(types)
    return store
