"""mrg-train's command line: options reach the training config, bad values are one-line errors."""

from __future__ import annotations

import pytest

import mrg_pipeline.models.train as train_module
from mrg_pipeline.cli import train as train_cli


def test_training_options_reach_the_arnet_training_and_model_configs(tmp_path, monkeypatch, capsys):
    seen = {}

    def fake_train(data, out, variant, cfg, **kwargs):
        seen["cfg"], seen["model"] = cfg, kwargs["model_config"]
        return {"sha256": "sha256:00", "threshold": 0.5, "metrics": {"steps": 0, "train_subset": {}}}

    monkeypatch.setattr(train_module, "train", fake_train)
    argv = ["arnet", "--data", str(tmp_path), "--out", str(tmp_path / "a.safetensors"), "--color-jitter", "0.35", "--quiet"]
    assert train_cli.main(argv) == 0
    assert seen["cfg"].color_jitter == pytest.approx(0.35)
    assert train_cli.main(argv[:-3] + ["--quiet"]) == 0
    assert seen["cfg"].color_jitter == 0.0  # off by default, as the shipped model was trained
    assert seen["cfg"].object_color == 0.0
    assert train_cli.main(argv[:-3] + ["--object-color", "0.5", "--quiet"]) == 0
    assert seen["cfg"].object_color == pytest.approx(0.5)
    assert seen["cfg"].object_tint == 0.0
    assert train_cli.main(argv[:-3] + ["--object-tint", "0.5", "--quiet"]) == 0
    assert seen["cfg"].object_tint == pytest.approx(0.5)
    assert seen["cfg"].scale_jitter == 0.0
    assert train_cli.main(argv[:-3] + ["--scale-jitter", "0.5", "--quiet"]) == 0
    assert seen["cfg"].scale_jitter == pytest.approx(0.5)
    assert seen["model"].input_scale == 0.5
    assert train_cli.main(argv[:-3] + ["--input-scale", "1.0", "--quiet"]) == 0
    assert seen["model"].input_scale == 1.0
    assert seen["model"].widths == (16, 32, 64, 128)
    assert train_cli.main(argv[:-3] + ["--widths", "32,64,128,256", "--quiet"]) == 0
    assert seen["model"].widths == (32, 64, 128, 256)
    assert seen["cfg"].part_evidence == "" and seen["cfg"].skip_images == 0
    seg = tmp_path / "affnet-rgb.safetensors"
    seg.write_bytes(b"")
    assert train_cli.main(argv[:-3] + ["--part-evidence", str(seg), "--skip-images", "988", "--quiet"]) == 0
    assert seen["cfg"].part_evidence == str(seg) and seen["cfg"].skip_images == 988
    assert seen["cfg"].evidence_stats == "mean+max"
    assert seen["model"].look_dropout == 0.0
    assert train_cli.main(argv[:-3] + ["--part-evidence", str(seg), "--look-dropout", "0.3", "--quiet"]) == 0
    assert seen["model"].look_dropout == pytest.approx(0.3)
    assert seen["cfg"].threshold_beta == 2.0  # the MRG threshold maximises F2 on training images by default
    assert train_cli.main(argv[:-3] + ["--threshold-beta", "1", "--quiet"]) == 0
    assert seen["cfg"].threshold_beta == 1.0
    capsys.readouterr()


@pytest.mark.parametrize("argv, words", [
    (["threshold"], "threshold needs --checkpoint"),
    (["threshold", "--checkpoint", "missing.safetensors"], "threshold needs --checkpoint"),
    (["arnet", "--threshold-beta", "0"], "--threshold-beta must be in (0, 100]"),
])
def test_threshold_refit_and_beta_mistakes_are_one_line_errors(tmp_path, capsys, argv, words):
    assert train_cli.main(argv + ["--data", str(tmp_path)]) != 0
    err = capsys.readouterr().err.strip()
    assert words in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("option", ["--color-jitter", "--object-color", "--object-tint", "--scale-jitter"])
@pytest.mark.parametrize("value", ["1.5", "-0.1"])
def test_a_probability_outside_zero_one_is_a_one_line_error(tmp_path, capsys, option, value):
    assert train_cli.main(["arnet", "--data", str(tmp_path), option, value]) != 0
    err = capsys.readouterr().err.strip()
    assert option in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("value", ["0", "3"])
def test_an_input_scale_out_of_range_is_a_one_line_error(tmp_path, capsys, value):
    assert train_cli.main(["arnet", "--data", str(tmp_path), "--input-scale", value]) != 0
    err = capsys.readouterr().err.strip()
    assert "--input-scale" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("value", ["32,64,128", "a,b,c,d", "0,32,64,128"])
def test_widths_that_are_not_four_channel_counts_are_a_one_line_error(tmp_path, capsys, value):
    assert train_cli.main(["arnet", "--data", str(tmp_path), "--widths", value]) != 0
    err = capsys.readouterr().err.strip()
    assert "--widths" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("option,value", [("--part-evidence", "{tmp}/missing.safetensors"), ("--skip-images", "-1")])
def test_a_missing_part_evidence_segmenter_or_negative_skip_is_a_one_line_error(tmp_path, capsys, option, value):
    assert train_cli.main(["arnet", "--data", str(tmp_path), option, value.format(tmp=tmp_path)]) != 0
    err = capsys.readouterr().err.strip()
    assert option in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("extra", [["--look-dropout", "0.3"], ["--part-evidence", "{seg}", "--look-dropout", "1"]])
def test_look_dropout_without_part_evidence_or_not_a_probability_is_a_one_line_error(tmp_path, capsys, extra):
    seg = tmp_path / "affnet-rgb.safetensors"
    seg.write_bytes(b"")
    assert train_cli.main(["arnet", "--data", str(tmp_path)] + [a.format(seg=seg) for a in extra]) != 0
    err = capsys.readouterr().err.strip()
    assert "--look-dropout" in err and len(err.splitlines()) == 1
