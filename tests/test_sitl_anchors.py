import re
from pathlib import Path

from gcs.sitl import UWB_ANCHORS_TABLE_6_1


def test_python_and_c_anchor_tables_agree():
    src = (Path(__file__).resolve().parents[1] / "firmware" / "sitl" / "sitl_sensors.c").read_text()
    body = re.search(r"TABLE_6_1\[6\]\[3\] = \{(.*?)\};", src, re.S).group(1)
    rows = [tuple(float(v) for v in r.split(",")) for r in re.findall(r"\{([^{}]*)\}", body)]
    assert rows == [tuple(map(float, a)) for a in UWB_ANCHORS_TABLE_6_1]
