"""The slider study's report: the readings x claims table."""
from mjxbal.runner import readings
from toyrobot.study import CLAIMS, READINGS


def write(result, out_dir, timings):
    rows = readings.write(out_dir, READINGS, CLAIMS, result)
    return {"rows": rows, "timings": timings}


def summary(payload):
    return "; ".join(f"{r['reading']}: {r['claim']} {r['measured']} ({'holds' if r['holds'] else 'fails'})"
                     for r in payload["rows"])
