"""Checkpoints: safetensors + JSON round trip without pickle; missing / foreign files are one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from safetensors.torch import save_file

from mrg_pipeline.cli import eval_visual
from mrg_pipeline.errors import MrgError
from mrg_pipeline.models.arnet import ARNet, ARNetConfig
from mrg_pipeline.models.checkpoint import (CheckpointError, load_arnet, load_checkpoint, load_state, resume_paths,
                                            save_checkpoint, save_state, sidecar)


def _net(variant="att+ct"):
    torch.manual_seed(0)
    return ARNet(ARNetConfig(variant=variant))


def test_round_trip_without_pickle(tmp_path):
    net = _net()
    path = tmp_path / "arnet-att+ct.safetensors"
    digest = save_checkpoint(path, net.state_dict(), {"variant": "att+ct", "config": net.cfg.to_dict(),
                                                      "data_hash": "abc", "threshold": 0.3, "metrics": {"RR@1": 1.0}})
    raw = path.read_bytes()
    assert not raw.startswith(b"\x80")  # not a pickle
    header_len = int.from_bytes(raw[:8], "little")
    header = json.loads(raw[8:8 + header_len])
    assert header["__metadata__"] == {"schema": "mrg-arnet/1", "model": "arnet"}
    meta = json.loads(sidecar(path).read_text())
    assert meta["data_hash"] == "abc" and meta["threshold"] == 0.3 and meta["sha256"] == digest
    loaded, meta2 = load_arnet(path)
    assert meta2["variant"] == "att+ct" and meta2["hash"] == digest
    assert loaded.cfg == net.cfg
    for k, v in net.state_dict().items():
        assert torch.equal(loaded.state_dict()[k], v)
    rgb = (np.random.default_rng(1).random((480, 640, 3)) * 255).astype(np.uint8)
    net.eval()
    assert net.build_graph(rgb) == loaded.build_graph(rgb)


def test_half_precision_checkpoint_loads_as_float32(tmp_path):
    net = _net("base")
    path = tmp_path / "b.safetensors"
    save_checkpoint(path, net.state_dict(), {"variant": "base", "config": net.cfg.to_dict()}, dtype=torch.float16)
    state, meta = load_checkpoint(path)
    assert meta["dtype"] == "float16"
    w = state["rel_cls.weight"]
    assert w.dtype == torch.float32 and torch.allclose(w, net.state_dict()["rel_cls.weight"], atol=1e-3)


def _one_line(err: Exception) -> str:
    msg = str(err)
    assert "\n" not in msg and msg
    return msg


def test_missing_and_foreign_checkpoints_are_one_line_errors(tmp_path):
    with pytest.raises(CheckpointError) as e:
        load_arnet(tmp_path / "nope.safetensors")
    assert "not found" in _one_line(e.value)
    other = tmp_path / "other.safetensors"
    save_file({"w": torch.zeros(2)}, str(other), metadata={"schema": "someone-else/3"})
    with pytest.raises(CheckpointError) as e:
        load_arnet(other)
    assert "schema 'someone-else/3'" in _one_line(e.value)
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"\x80\x04not a safetensors file at all")
    with pytest.raises(CheckpointError) as e:
        load_arnet(junk)
    assert "not a readable safetensors" in _one_line(e.value)
    # weights of another variant under the right schema
    net = _net("base")
    path = tmp_path / "x.safetensors"
    save_checkpoint(path, net.state_dict(), {"variant": "att+ct", "config": ARNetConfig(variant="att+ct").to_dict()})
    with pytest.raises(MrgError) as e:
        load_arnet(path)
    assert "does not fit" in _one_line(e.value)


def test_cli_reports_a_missing_checkpoint_in_one_line(tmp_path, capsys):
    (tmp_path / "index.json").write_text(json.dumps({"schema": "mrg-dataset-index/1", "split": "test", "ids": []}))
    rc = eval_visual.main(["--data", str(tmp_path), "--checkpoint", str(tmp_path / "missing.safetensors"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.startswith("mrg-eval-visual: error:") and "\n" not in err


def test_resume_state_round_trip(tmp_path):
    net = _net("ct")
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    loss = sum(p.sum() for p in net.parameters())
    loss.backward()
    opt.step()
    path = tmp_path / "run.safetensors"
    save_state(path, net, opt, {"epoch": 2, "position": 5, "step": 17})
    assert all(p.exists() for p in resume_paths(path))
    net2 = _net("ct")
    opt2 = torch.optim.Adam(net2.parameters(), lr=5.0)
    info = load_state(path, net2, opt2)
    assert info["step"] == 17 and opt2.param_groups[0]["lr"] == 1e-3
    for (k, v), (_, v2) in zip(net.state_dict().items(), net2.state_dict().items()):
        assert torch.equal(v, v2), k
    s1, s2 = opt.state_dict()["state"], opt2.state_dict()["state"]
    assert s1.keys() == s2.keys()
    for i in s1:
        for key in s1[i]:
            assert torch.equal(torch.as_tensor(s1[i][key]), torch.as_tensor(s2[i][key]))
