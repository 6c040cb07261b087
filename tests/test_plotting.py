import numpy as np
from conftest import paper_config_dict
from PIL import Image

from pfollow.io.config import parse_config
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import recording_from_result


def test_figures_are_drawn(tmp_path):
    data = paper_config_dict("linear_two_params")
    data["simulation"]["duration"] = 0.3
    exp = build_experiment(parse_config(data))
    rec = recording_from_result(exp.run(), exp)
    paths = rec.plot(tmp_path)
    assert len(paths) == 5
    for p in paths:
        img = np.asarray(Image.open(p).convert("L"), dtype=float)
        assert img.std() > 5.0  # not a blank canvas
