"""Policy file: MLP/LSTM round trip; corrupt, other-layout and pickle-needing files refused; latency."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import torch

from prpd_core import contract
from prpd_core.rl.networks import ActorCritic
from prpd_core.rl.policy_file import PolicyFileError, load_policy, save_policy
from prpd_core.toy import LAYOUT as TOY_LAYOUT


def _trained_looking(arch: str) -> ActorCritic:
    torch.manual_seed(1)
    ac = ActorCritic(contract.NUM_OBS, contract.NUM_ACTIONS, arch, (32, 16), lstm_size=8)
    with torch.no_grad():
        for p in ac.actor.parameters():
            p.normal_(0.0, 0.5)  # large weights, so that some actions saturate at +-1
    ac.normalizer.update(torch.randn(500, contract.NUM_OBS) * 0.1 + 0.05)
    return ac


def _save(ac: ActorCritic, path, layout=contract.LAYOUT) -> str:
    return save_policy(path, ac.state_dict(), ac.architecture(), layout, list(contract.ACTION_MAX),
                       {"seed": 3, "schedule": {"ladder": [70, 10]}})


@pytest.mark.parametrize("arch", ["mlp", "lstm"])
def test_round_trip_matches_torch(arch: str, tmp_path) -> None:
    ac = _trained_looking(arch)
    sha = _save(ac, tmp_path / "p.npz")
    pol = load_policy(tmp_path / "p.npz")
    assert pol.sha256 == sha and pol.metadata["seed"] == 3
    assert np.allclose(pol.action_max, contract.ACTION_MAX)
    obs_seq = torch.randn(6, contract.NUM_OBS) * 0.1
    hidden = ac.initial_hidden(1)
    pol.reset()
    saturated = 0
    for obs in obs_seq:
        with torch.no_grad():
            feat, hidden = ac.features(obs[None], hidden)
            want = ac.distribution(feat).loc.clamp(-1, 1)[0].numpy()
        got = pol.act(obs.numpy())
        assert got.shape == (contract.NUM_ACTIONS,) and got.dtype == np.float32
        assert np.allclose(got, want, atol=1e-5)
        saturated += int(np.any(np.abs(got) == 1.0))
    assert saturated > 0
    # reset() clears the recurrent state: the first action repeats
    pol.reset()
    first = pol.act(obs_seq[0].numpy())
    pol.reset()
    assert np.allclose(pol.act(obs_seq[0].numpy()), first)


def test_wrong_layout_is_refused(tmp_path) -> None:
    _save(_trained_looking("mlp"), tmp_path / "toy.npz", layout=TOY_LAYOUT)
    with pytest.raises(PolicyFileError, match="different layout"):
        load_policy(tmp_path / "toy.npz")
    with pytest.raises(PolicyFileError, match="8 inputs are not 1 observation"):  # the layout's, not the network's
        load_policy(tmp_path / "toy.npz", expected_layout=TOY_LAYOUT)
    swapped = dict(contract.LAYOUT, observation=list(reversed(contract.LAYOUT["observation"])))
    _save(_trained_looking("mlp"), tmp_path / "swapped.npz", layout=swapped)
    with pytest.raises(PolicyFileError, match="observation"):
        load_policy(tmp_path / "swapped.npz")


def test_corrupt_files_are_refused(tmp_path) -> None:
    path = tmp_path / "p.npz"
    _save(_trained_looking("mlp"), path)
    raw = path.read_bytes()
    (tmp_path / "trunc.npz").write_bytes(raw[: len(raw) // 2])
    flipped = bytearray(raw)
    for i in range(200, len(raw) - 200, 97):
        flipped[i] ^= 0xFF
    (tmp_path / "flip.npz").write_bytes(bytes(flipped))
    (tmp_path / "empty.npz").write_bytes(b"")
    (tmp_path / "text.npz").write_text("not a policy\n")
    for name in ("trunc.npz", "flip.npz", "empty.npz", "text.npz"):
        with pytest.raises(PolicyFileError) as info:
            load_policy(tmp_path / name)
        assert "\n" not in str(info.value)
    with pytest.raises(PolicyFileError, match="cannot read"):
        load_policy(tmp_path / "missing.npz")


def test_missing_tensor_and_bad_shape_are_refused(tmp_path) -> None:
    ac = _trained_looking("mlp")
    state = ac.state_dict()
    short = {k: v for k, v in state.items() if k != "actor.2.weight"}
    save_policy(tmp_path / "a.npz", short, ac.architecture(), contract.LAYOUT, list(contract.ACTION_MAX), {})
    with pytest.raises(PolicyFileError, match="missing"):
        load_policy(tmp_path / "a.npz")
    arch = dict(ac.architecture(), hidden=[64, 16])
    save_policy(tmp_path / "b.npz", state, arch, contract.LAYOUT, list(contract.ACTION_MAX), {})
    with pytest.raises(PolicyFileError, match="shape"):
        load_policy(tmp_path / "b.npz")


def test_pickle_needing_files_are_refused(tmp_path) -> None:
    # an .npz whose member is an object array (loading it would unpickle)
    meta = np.frombuffer(b'{"format": "prpd-policy"}', dtype=np.uint8)
    np.savez(tmp_path / "obj.npz", **{"meta.json": meta, "param/x": np.array([{"a": 1}], dtype=object)})
    with pytest.raises(PolicyFileError, match="pickle"):
        load_policy(tmp_path / "obj.npz")
    # a plain pickle
    (tmp_path / "plain.pkl").write_bytes(pickle.dumps({"weights": [1, 2, 3]}))
    with pytest.raises(PolicyFileError, match="pickle"):
        load_policy(tmp_path / "plain.pkl")
    # a torch checkpoint (zip + pickle): not a policy file
    torch.save({"w": torch.zeros(2)}, tmp_path / "t.pt")
    with pytest.raises(PolicyFileError):
        load_policy(tmp_path / "t.pt")
