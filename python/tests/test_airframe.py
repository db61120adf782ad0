"""The rotor layout from Python: ``Params(layout=...)`` and the built-in ``crazyflie``, flown
by the controllers as they ship at 100 and 500 Hz."""

import pytest

import neuroquad


def test_the_layout_is_a_param_checked_by_name():
    assert neuroquad.Params().layout == "+"
    p = neuroquad.Params(layout="x")
    assert p.layout == "x" and p.to_dict()["layout"] == "x"
    assert neuroquad.Params(**p.to_dict()) == p
    assert p != neuroquad.Params()
    with pytest.raises(ValueError, match="layout"):
        neuroquad.Params(layout="h")
    with pytest.raises(TypeError, match="layout"):
        neuroquad.Params(layout=1)


@pytest.mark.parametrize("ts", [0.01, 0.002])
def test_the_crazyflie_flies_out_of_the_box(ts):
    for name in ("se3-tuned", "neural-smc-vehicle"):
        r = neuroquad.run("crazyflie", controller=name, set={"airframe.ts_s": ts})
        assert r.summary["completed"], (name, ts, r.summary.get("error"))
        assert r.summary["pos_rmse_m"] < 0.06, (name, ts, r.summary["pos_rmse_m"])
