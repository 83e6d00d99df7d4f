"""The Periodic Autoencoder: FFT parameters in Hz, config validation, finite outputs for flat input, learning the
frequency and amplitude of synthetic sinusoids, phase robustness, determinism and the checkpoint file."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
import torch
from pydantic import ValidationError

from limmt.errors import LimmtError
from limmt.stages.embed.pae import (
    PAECheckpointError,
    PAEConfig,
    PeriodicAutoencoder,
    TrainedPAE,
    fft_parameters,
    train_pae,
)

FEATURES = 16
SMALL = dict(rate_hz=10.0, kernel_s=2.0, epochs=10, learning_rate=1e-3)
"""A model that learns the sinusoids in seconds: T = 41, K = 21; the higher rate pays for the few steps."""


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's rank correlation of two 1-D samples without ties."""
    ranks = [np.argsort(np.argsort(x)).astype(float) for x in (a, b)]
    return float(np.corrcoef(*ranks)[0, 1])


def sinusoids(frequency: np.ndarray, amplitude: np.ndarray, phase: np.ndarray, config: PAEConfig) -> np.ndarray:
    """(N, FEATURES, T) float32 windows: feature c of window n is ``offset_c + gain_c·a_n·sin(2π f_n t + φ_nc)``,
    t in s from the window centre, with fixed per-feature gains and offsets (for the normalisation to undo)."""
    fixed = np.random.default_rng(99)
    gain, offset = fixed.uniform(0.5, 2.0, FEATURES), fixed.normal(0.0, 1.0, FEATURES)
    t = (np.arange(config.frames) - config.frames // 2) / config.rate_hz
    wave = np.sin(2 * np.pi * frequency[:, None, None] * t + phase[:, :, None])
    return (offset[:, None] + gain[:, None] * amplitude[:, None, None] * wave).astype(np.float32)


def draw(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per window a frequency in 0.5-3 Hz and an amplitude in 0.25-4 (log-uniform); per window and feature an
    independent random phase."""
    return (rng.uniform(0.5, 3.0, n), np.exp(rng.uniform(math.log(0.25), math.log(4.0), n)),
            rng.uniform(0.0, 2 * np.pi, (n, FEATURES)))


@pytest.fixture(scope="module")
def trained() -> TrainedPAE:
    config = PAEConfig(**SMALL)
    return train_pae(sinusoids(*draw(np.random.default_rng(0), 2000), config), config)


# ---------------------------------------------------------------------------------------------------- parameters


def test_fft_parameters_of_whole_cycle_sinusoids_are_exact_and_in_hz():
    window_s, frames = 4.0, 61  # 15 Hz
    dt = window_s / (frames - 1)
    t = torch.arange(frames, dtype=torch.float64) * dt
    cycles = torch.tensor([[1.0, 3.0, 7.0], [2.0, 12.0, 30.0]], dtype=torch.float64)  # 30 = the last bin
    frequency = cycles / (frames * dt)  # Hz
    amplitude = torch.tensor([[0.5, 2.0, 1.0], [3.0, 0.1, 1.5]], dtype=torch.float64)
    offset = torch.tensor([[0.0, -1.0, 2.0], [0.3, 0.0, -0.2]], dtype=torch.float64)
    phase = torch.tensor([[0.1, 1.0, 2.0], [3.0, 4.0, 1.5707963]], dtype=torch.float64)
    latent = amplitude[..., None] * torch.sin(2 * math.pi * frequency[..., None] * t + phase[..., None])
    latent = latent + offset[..., None]
    a, f, b = fft_parameters(latent, window_s)
    assert a.shape == f.shape == b.shape == (2, 3)
    torch.testing.assert_close(f, frequency, rtol=1e-9, atol=1e-9)
    assert f[0, 0].item() == pytest.approx(15.0 / 61)  # one cycle over the 61 frames of 1/15 s
    # The last bin (30 cycles over 61 frames) is a whole bin but not the Nyquist one, so its amplitude is exact too.
    torch.testing.assert_close(a, amplitude, rtol=1e-9, atol=1e-9)
    torch.testing.assert_close(b, offset, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("level", [0.0, 0.7, -123.4])
def test_a_flat_latent_gives_zero_amplitude_and_frequency_and_finite_gradients(level):
    # float32: the FFT of a constant leaves roundoff in the bins, which must not read as an oscillation.
    latent = torch.full((2, 3, 21), level, requires_grad=True)
    a, f, b = fft_parameters(latent, 2.0)
    assert torch.equal(a, torch.zeros(2, 3)) and torch.equal(f, torch.zeros(2, 3))
    torch.testing.assert_close(b, torch.full((2, 3), level))
    (a + f + b).sum().backward()
    assert torch.isfinite(latent.grad).all()


def test_model_shapes_and_zero_input_is_finite():
    config = PAEConfig(rate_hz=5.0, kernel_s=2.0)
    model = PeriodicAutoencoder(FEATURES, config.frames, config.window_s, config.channels, config.width(FEATURES),
                                config.kernel)
    assert config.frames == 21 and config.kernel == 11 and config.width(FEATURES) == 8
    windows = torch.zeros(4, FEATURES, config.frames)
    reconstruction, params = model(windows)
    assert reconstruction.shape == (4, FEATURES, 21)
    assert all(value.shape == (4, 8) for value in params)
    assert all(torch.isfinite(value).all() for value in (reconstruction, *params))
    assert (params.phase.abs() <= 0.5).all()
    reconstruction.square().mean().backward()
    assert all(torch.isfinite(p.grad).all() for p in model.parameters())


# ---------------------------------------------------------------------------------------------------- config


@pytest.mark.parametrize("settings", [dict(rate_hz=15.25), dict(rate_hz=29.9), dict(window_s=3.5, rate_hz=5.0)])
def test_a_window_without_an_odd_frame_count_is_refused_with_the_reason(settings):
    with pytest.raises(ValidationError, match="must be an even whole number.*odd number of frames"):
        PAEConfig(**settings)


def test_config_checks_the_kernel_the_device_and_unknown_keys():
    with pytest.raises(ValidationError, match="kernel_s"):
        PAEConfig(kernel_s=1.1)
    with pytest.raises(ValidationError, match="longer than the window"):
        PAEConfig(kernel_s=6.0)
    with pytest.raises(ValidationError, match="not a torch device"):
        PAEConfig(device="gpu-please")
    with pytest.raises(ValidationError, match="extra"):
        PAEConfig(window=4.0)
    defaults = PAEConfig()
    assert (defaults.frames, defaults.kernel, defaults.stride, defaults.width(64)) == (61, 31, 8, 21)
    assert PAEConfig(kernel_s=None).kernel == 61


# ---------------------------------------------------------------------------------------------------- learning


def test_frequency_and_amplitude_rank_windows_like_the_truth(trained, capsys):
    frequency, amplitude, phase = draw(np.random.default_rng(1), 1000)
    a, f = trained.encode(sinusoids(frequency, amplitude, phase, trained.config))
    assert a.shape == f.shape == (1000, 8) and a.dtype == f.dtype == np.float64
    train_a, _ = trained.encode(sinusoids(*draw(np.random.default_rng(0), 2000), trained.config))
    channel = int(np.argmax(train_a.mean(axis=0)))  # the most energetic channel over the training set
    rho_f = spearman(f[:, channel], frequency)
    rho_a = spearman(a.sum(axis=1), amplitude)  # Σ_k A: one channel's A also depends on its gain at the frequency
    with capsys.disabled():
        print(f"\nPAE: Spearman of F[most energetic channel {channel}] with the true frequency {rho_f:.3f}, "
              f"of Σ A with the true amplitude {rho_a:.3f}; final loss {trained.final_loss:.3f}")
    assert rho_f >= 0.9
    assert rho_a >= 0.9
    assert len(trained.losses) == 10 and trained.losses[-1] < trained.losses[0]


def test_a_motionless_window_has_no_amplitude_or_frequency(trained):
    pose = np.random.default_rng(4).normal(size=(3, FEATURES, 1)).astype(np.float32)
    a, f = trained.encode(np.repeat(pose, trained.frames, axis=2))
    assert np.all(f == 0.0) and np.all(a == 0.0)


def test_a_time_shift_moves_the_embedding_less_than_another_frequency_or_amplitude(trained, capsys):
    rng = np.random.default_rng(2)
    n = 400
    frequency, amplitude, phase = draw(rng, n)
    # The copy, shifted in time by 0.1-0.9 of a period: every feature's phase advances by the same angle.
    shifted = phase + 2 * np.pi * rng.uniform(0.1, 0.9, n)[:, None]
    # The other window: the same phases, and either a frequency 0.4-1 Hz away or an amplitude 1.5-2.5 times
    # larger or smaller (half the triplets each).
    other_f, other_a = frequency.copy(), amplitude.copy()
    half = np.arange(n) < n // 2
    step = rng.uniform(0.4, 1.0, n)
    other_f[half] = np.where(frequency[half] + step[half] <= 3.0, frequency[half] + step[half],
                             frequency[half] - step[half])
    ratio = rng.uniform(1.5, 2.5, n) ** rng.choice([-1.0, 1.0], n)
    other_a[~half] = amplitude[~half] * ratio[~half]
    config = trained.config
    windows = np.concatenate([sinusoids(frequency, amplitude, phase, config),
                              sinusoids(frequency, amplitude, shifted, config),
                              sinusoids(other_f, other_a, phase, config)])
    embedding = np.concatenate(trained.encode(windows), axis=1)  # [A, F], 2k
    embedding = (embedding - embedding.mean(axis=0)) / embedding.std(axis=0)
    anchor, copy, other = np.split(embedding, 3)
    near = np.linalg.norm(anchor - copy, axis=1)
    far = np.minimum(np.linalg.norm(anchor - other, axis=1), np.linalg.norm(copy - other, axis=1))
    share = float(np.mean(near < far))
    by_kind = [float(np.mean((near < far)[kind])) for kind in (half, ~half)]
    with capsys.disabled():
        print(f"\nPAE: the shifted copy is nearer than the other window in {share:.1%} of {n} triplets "
              f"({by_kind[0]:.1%} other frequency, {by_kind[1]:.1%} other amplitude)")
    assert share >= 0.95


# ---------------------------------------------------------------------------------------------------- reproducibility


def _tiny() -> tuple[np.ndarray, PAEConfig]:
    config = PAEConfig(rate_hz=5.0, kernel_s=2.0, epochs=2, batch_size=16, learning_rate=1e-3, seed=7)
    return sinusoids(*draw(np.random.default_rng(3), 96), config), config


def test_the_same_seed_gives_the_same_model_and_leaves_global_state_alone(tmp_path):
    windows, config = _tiny()
    rng_state, threads = torch.get_rng_state(), torch.get_num_threads()
    deterministic = torch.are_deterministic_algorithms_enabled()
    epochs, batches = [], []
    first = train_pae(windows, config, on_epoch=lambda e, loss: epochs.append((e, loss)),
                      on_batch=lambda done, total, loss: batches.append((done, total)))
    assert torch.equal(torch.get_rng_state(), rng_state) and torch.get_num_threads() == threads
    assert torch.are_deterministic_algorithms_enabled() == deterministic
    second = train_pae(windows, config)
    for name, tensor in first.model.state_dict().items():
        assert torch.equal(tensor, second.model.state_dict()[name]), name
    assert first.losses == second.losses == [loss for _, loss in epochs]
    assert [e for e, _ in epochs] == [1, 2] and batches == [(i, 12) for i in range(1, 13)]
    for one, two in zip(first.encode(windows), second.encode(windows)):
        np.testing.assert_allclose(one, two, rtol=0, atol=1e-6)
    assert first.save(tmp_path / "first.pt") == second.save(tmp_path / "second.pt")  # the same file, byte for byte
    other = train_pae(windows, config.model_copy(update={"seed": 8}))
    assert not torch.equal(other.model.phase_weight, first.model.phase_weight)


def test_encode_checks_the_window_shape():
    windows, config = _tiny()
    model = train_pae(windows[:8], config.model_copy(update={"epochs": 1}))
    with pytest.raises(ValueError, match=r"\(N, 16, 21\)"):
        model.encode(windows[:, :, :-2])
    with pytest.raises(ValueError, match="non-finite"):
        model.encode(np.full_like(windows[:2], np.nan))
    assert model.encode(windows[:0])[0].shape == (0, 8)


# ---------------------------------------------------------------------------------------------------- checkpoint


def test_save_and_load_round_trip(tmp_path):
    windows, config = _tiny()
    model = train_pae(windows, config)
    path = tmp_path / "models" / "pae.pt"
    digest = model.save(path)
    assert digest == model.digest == hashlib.sha256(path.read_bytes()).hexdigest()
    assert [p.name for p in path.parent.iterdir()] == ["pae.pt"]  # no temporary file left behind
    loaded = TrainedPAE.load(path)
    assert loaded.digest == digest and loaded.config == config and loaded.losses == model.losses
    np.testing.assert_array_equal(loaded.mean, model.mean)
    np.testing.assert_array_equal(loaded.std, model.std)
    for one, two in zip(model.encode(windows), loaded.encode(windows)):
        np.testing.assert_array_equal(one, two)
    assert not loaded.model.training


def test_a_file_that_is_not_a_checkpoint_is_a_limmt_error_naming_it(tmp_path):
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a checkpoint\xff" * 10)
    with pytest.raises(LimmtError, match="garbage.pt: not a limmt PAE checkpoint"):
        TrainedPAE.load(garbage)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(PAECheckpointError, match="foreign.pt: .*format tag"):
        TrainedPAE.load(foreign)
    with pytest.raises(PAECheckpointError, match="missing.pt: cannot read"):
        TrainedPAE.load(tmp_path / "missing.pt")
    windows, config = _tiny()
    good = tmp_path / "good.pt"
    train_pae(windows[:8], config.model_copy(update={"epochs": 1})).save(good)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[:-100])
    with pytest.raises(PAECheckpointError, match="truncated.pt"):
        TrainedPAE.load(truncated)
    payload = torch.load(good, weights_only=True)
    payload["version"] = 99
    newer = tmp_path / "newer.pt"
    torch.save(payload, newer)
    with pytest.raises(PAECheckpointError, match="newer.pt: .*version 99.*upgrade"):
        TrainedPAE.load(newer)
    payload["version"], payload["features"] = 1, 17
    misshapen = tmp_path / "misshapen.pt"
    torch.save(payload, misshapen)
    with pytest.raises(PAECheckpointError, match="misshapen.pt: corrupt"):
        TrainedPAE.load(misshapen)
