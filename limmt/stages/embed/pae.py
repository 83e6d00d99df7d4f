"""The Periodic Autoencoder of Harmonic Motion Embedding (paper §3.2, after DeepPhase).

A window of C normalised motion features over T frames is encoded into k latent curves; each curve is reduced by
its Fourier spectrum to an amplitude A, a frequency F (Hz), an offset B and, through a learned linear map, a phase
φ (cycles); the decoder reconstructs the window from the sinusoids ``A·sin(2π(F·t + φ)) + B`` alone, so training
on the reconstruction loss makes (A, F) describe the window's intensity and pace whatever its phase. The embedding
of a window is its (A, F), 2k numbers.

``train_pae`` fits a model to (N, C, T) windows of raw features; the ``TrainedPAE`` it returns encodes windows and
saves itself to one checkpoint file, which ``TrainedPAE.load`` reads back.

Where this departs from the reference (AI4Animation's PAE.py), and why: the features are standardised over the
training set (the reference takes them as they come); there is no LayerNorm over time, which erases each window's
scale, so A could not carry a motion's intensity; the convolutions hold the edge frames rather than pad with
zeros, whose jumps pull F off; kernels span 2 s by default rather than the whole window, for half the cost on a
CPU with the frequencies learnt as well; FFT bin j maps to its true frequency (see :func:`fft_parameters`); and
a curve flat up to float roundoff gets F = 0, not noise.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch
from torch import nn

from limmt.errors import LimmtError
from limmt.stages.embed.pae_config import PAEConfig

FORMAT = "limmt-pae"
"""The format tag of a checkpoint file."""
FORMAT_VERSION = 1
"""Bump when a checkpoint's layout changes; a reader refuses versions newer than its own."""

ENCODE_BATCH = 1024
"""Windows per forward pass when encoding: bounds memory, not the result."""
STATS_CHUNK = 4096
"""Windows per chunk when fitting the normalisation, so no float64 copy of the whole training set is made."""
POWER_EPS = 1e-12
"""Latent units²: a latent curve with no more spectral power (DC left out) is flat, with A = F = 0."""
ROUNDOFF_UNITS = 100
"""A latent curve whose power is within this many float epsilons of its DC term (in amplitude) is flat too."""


class PAEParameters(NamedTuple):
    """The periodic parameters of a batch of windows, each (B, k) float32."""

    amplitude: torch.Tensor
    """Latent units: A, the sinusoid's amplitude."""
    frequency: torch.Tensor
    """Hz: F, the power-weighted mean frequency of the latent curve."""
    offset: torch.Tensor
    """Latent units: B, the curve's mean."""
    phase: torch.Tensor
    """Cycles in (−0.5, 0.5]: φ, the sinusoid's phase at the window centre."""


def fft_parameters(latent: torch.Tensor, window_s: float) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Amplitude, frequency and offset of (B, k, T) latent curves whose T frames span ``window_s`` seconds.

    From the real FFT over time with the DC term left out, the power |X_j|² of bins j = 1 .. T//2 gives
    ``F = Σ f_j·|X_j|² / Σ |X_j|²`` in Hz and ``A = 2·sqrt(Σ |X_j|²) / T``; ``B = Re(X_0) / T`` is the mean. Bin j
    is ``f_j = j / (T·dt)`` Hz with the frame period ``dt = window_s / (T − 1)``: the true frequency of the bin, so
    a sinusoid of amplitude a with a whole number of cycles over the T frames gives exactly A = a and its F.
    (The reference maps bin j to ``j / window_s``, which is off by T/(T−1).) A flat curve, up to float roundoff,
    gives A = F = 0.

    Returns:
        amplitude, frequency (Hz), offset: each (B, k), the dtype of ``latent``.
    """
    frames = latent.shape[-1]
    spectrum = torch.fft.rfft(latent, dim=-1)
    bins = spectrum[..., 1:]
    power = bins.real.square() + bins.imag.square()  # not |X|²: abs() has no gradient at 0
    frequencies = torch.arange(1, bins.shape[-1] + 1, dtype=latent.dtype, device=latent.device) * (
        (frames - 1) / (frames * window_s))
    total = power.sum(dim=-1)
    dc = spectrum[..., 0].real
    # Power within float roundoff of the DC term is no oscillation: a curve that is constant up to roundoff (a
    # window of a motionless pose) would otherwise get an F that is noise anywhere up to the Nyquist rate.
    flat = total <= (ROUNDOFF_UNITS * torch.finfo(latent.dtype).eps * dc) ** 2 + POWER_EPS
    safe = torch.where(flat, torch.ones_like(total), total)  # keeps the unused branch's gradient finite
    zero = torch.zeros_like(total)
    frequency = torch.where(flat, zero, (power * frequencies).sum(dim=-1) / safe)
    amplitude = torch.where(flat, zero, 2.0 * safe.sqrt() / frames)
    return amplitude, frequency, dc / frames


class HoldConv1d(nn.Conv1d):
    """A Conv1d of odd kernel K that keeps the length: the input is extended by (K − 1)/2 frames at each end that
    hold its first and last frames.

    Zero padding would read as a jump to 0 at each end, whose broadband power pulls the latent curves' F away from
    the motion's (a most energetic channel's F ranked windows by frequency with Spearman 0.70-0.92 with zeros,
    0.99 with held edges, in trials on synthetic sinusoids). The hold is built from expanded slices, not
    ``padding_mode="replicate"``, whose CUDA backward has no deterministic kernel.
    """

    def __init__(self, inputs: int, outputs: int, kernel: int) -> None:
        if kernel % 2 == 0:
            raise ValueError(f"HoldConv1d needs an odd kernel, got {kernel}")
        super().__init__(inputs, outputs, kernel)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, inputs, T) → (B, outputs, T)."""
        pad = self.kernel_size[0] // 2
        held = (x[..., :1].expand(-1, -1, pad), x, x[..., -1:].expand(-1, -1, pad))
        return super().forward(torch.cat(held, dim=-1))


class PeriodicAutoencoder(nn.Module):
    """DeepPhase's periodic autoencoder: (B, C, T) normalised windows → k sinusoids → (B, C, T) reconstruction.

    Encoder: conv(C → H) → ELU → conv(H → k), giving k latent curves; their FFT parameters and learned phases make
    k sinusoids, from which the decoder, conv(k → H) → ELU → conv(H → C), reconstructs the window. Every conv is a
    :class:`HoldConv1d` of kernel K.

    Unlike the reference there is no LayerNorm over time after the first conv of each half: normalising every
    window over its own frames removes its scale, so A could not tell a strong motion from the same motion done
    gently (in trials, Spearman of ΣA with the true amplitude 0.2-0.3 with it, above 0.9 without). The input
    features are standardised over the training set instead, which keeps the scale of the layers in hand.
    """

    def __init__(self, features: int, frames: int, window_s: float, channels: int, hidden: int,
                 kernel: int) -> None:
        super().__init__()
        if frames % 2 == 0:
            raise ValueError(f"PeriodicAutoencoder needs an odd number of frames, got {frames}")
        self.features, self.frames, self.window_s, self.channels = features, frames, window_s, channels
        self.encoder = nn.Sequential(HoldConv1d(features, hidden, kernel), nn.ELU(),
                                     HoldConv1d(hidden, channels, kernel))
        # Phase: one Linear(T → 2) per latent curve, all k at once as a (k, T, 2) weight, with nn.Linear's
        # initialisation.
        bound = 1.0 / math.sqrt(frames)
        self.phase_weight = nn.Parameter(torch.empty(channels, frames, 2).uniform_(-bound, bound))
        self.phase_bias = nn.Parameter(torch.empty(channels, 2).uniform_(-bound, bound))
        self.decoder = nn.Sequential(HoldConv1d(channels, hidden, kernel), nn.ELU(),
                                     HoldConv1d(hidden, features, kernel))
        # s: the frame times, 0 at the window centre, where the phase is measured.
        self.register_buffer("time", torch.linspace(-window_s / 2, window_s / 2, frames), persistent=False)

    def encode(self, windows: torch.Tensor) -> PAEParameters:
        """The periodic parameters of (B, C, T) normalised windows."""
        latent = self.encoder(windows)
        amplitude, frequency, offset = fft_parameters(latent, self.window_s)
        projection = torch.einsum("bkt,ktd->bkd", latent, self.phase_weight) + self.phase_bias
        phase = torch.atan2(projection[..., 1], projection[..., 0]) / (2 * math.pi)
        return PAEParameters(amplitude, frequency, offset, phase)

    def forward(self, windows: torch.Tensor) -> tuple[torch.Tensor, PAEParameters]:
        """Reconstruct (B, C, T) normalised windows; returns the (B, C, T) reconstruction and the parameters."""
        params = self.encode(windows)
        angle = 2 * math.pi * (params.frequency[..., None] * self.time + params.phase[..., None])
        signal = params.amplitude[..., None] * torch.sin(angle) + params.offset[..., None]
        return self.decoder(signal), params


class PAECheckpointError(LimmtError):
    """A file that is not a readable limmt PAE checkpoint."""

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{path}: {reason}")


class TrainedPAE:
    """A trained Periodic Autoencoder with the feature normalisation it was trained with.

    Attributes:
        config: the settings it was trained with.
        model: the network, in eval mode.
        mean, std: (C,) float32, the per-feature normalisation ``(x − mean) / std`` in feature units, std floored.
        losses: the mean training loss of each epoch (MSE of the normalised features, so 1 is a model that only
            knows the means).
        digest: sha256 (hex) of the checkpoint file the model was last saved to or loaded from; None before.
    """

    def __init__(self, config: PAEConfig, model: PeriodicAutoencoder, mean: np.ndarray, std: np.ndarray,
                 losses: list[float], digest: str | None = None) -> None:
        self.config = config
        self.model = model.eval()
        self.mean = np.asarray(mean, dtype=np.float32)
        self.std = np.asarray(std, dtype=np.float32)
        self.losses = list(losses)
        self.digest = digest

    @property
    def features(self) -> int:
        """C, the features of a window."""
        return self.model.features

    @property
    def frames(self) -> int:
        """T, the frames of a window."""
        return self.model.frames

    @property
    def final_loss(self) -> float:
        """The mean training loss of the last epoch."""
        return self.losses[-1]

    def encode(self, windows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Amplitude and frequency of (N, C, T) windows of raw features (any float dtype; may be a memory map).

        Returns:
            amplitude: (N, k) float64, latent units.
            frequency: (N, k) float64, Hz.
        """
        windows = _check_windows(windows, self.features, self.frames)
        device = self.model.time.device
        mean, std = (torch.from_numpy(v)[:, None].to(device) for v in (self.mean, self.std))
        amplitude = np.zeros((len(windows), self.model.channels))
        frequency = np.zeros_like(amplitude)
        with torch.inference_mode():
            for start in range(0, len(windows), ENCODE_BATCH):
                batch = _batch(windows[start:start + ENCODE_BATCH], device)
                finite = torch.isfinite(batch).flatten(1).all(dim=1)
                if not finite.all():
                    first = start + int(torch.nonzero(~finite)[0, 0])
                    raise ValueError(f"PAE window {first} holds non-finite values")
                params = self.model.encode((batch - mean) / std)
                amplitude[start:start + len(batch)] = params.amplitude.cpu().numpy()
                frequency[start:start + len(batch)] = params.frequency.cpu().numpy()
        return amplitude, frequency

    def save(self, path: str | Path) -> str:
        """Write the model to the one file ``path`` (atomically: a reader sees the old file or the whole new one);
        returns the file's sha256 (hex), which also becomes ``digest``."""
        path = Path(path)
        payload = {  # tensors and plain values only, so that load can use weights_only
            "format": FORMAT, "version": FORMAT_VERSION, "config": self.config.model_dump(mode="json"),
            "features": self.features, "state_dict": self.model.state_dict(),
            "mean": torch.from_numpy(self.mean), "std": torch.from_numpy(self.std), "losses": self.losses,
        }
        buffer = io.BytesIO()
        torch.save(payload, buffer)
        data = buffer.getvalue()
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        try:
            with os.fdopen(handle, "wb") as file:
                file.write(data)
                file.flush()
                os.fsync(file.fileno())
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
        self.digest = hashlib.sha256(data).hexdigest()
        return self.digest

    @classmethod
    def load(cls, path: str | Path, map_location: str | torch.device = "cpu") -> TrainedPAE:
        """Read a checkpoint :meth:`save` wrote, the model on ``map_location``.

        Raises:
            PAECheckpointError: (a ``LimmtError``) naming the file when it is missing or unreadable, not a limmt
                PAE checkpoint, written by a newer limmt, or inconsistent.
        """
        path = Path(path)
        try:
            data = path.read_bytes()  # once: the digest is of the very bytes loaded
        except OSError as error:
            raise PAECheckpointError(path, f"cannot read the PAE checkpoint: {error.strerror or error}") from None
        try:  # weights_only: a checkpoint holds tensors and plain values, never code to run
            payload = torch.load(io.BytesIO(data), map_location=map_location, weights_only=True)
        except Exception as error:  # torch raises many kinds for a file that is not one of its own
            raise PAECheckpointError(path, f"not a limmt PAE checkpoint ({type(error).__name__})") from None
        if not isinstance(payload, dict) or payload.get("format") != FORMAT:
            raise PAECheckpointError(path, f"not a limmt PAE checkpoint (no {FORMAT!r} format tag)")
        version = payload.get("version")
        if not isinstance(version, int) or version > FORMAT_VERSION:
            raise PAECheckpointError(path, f"PAE checkpoint format version {version!r}; this limmt reads versions "
                                           f"up to {FORMAT_VERSION}: upgrade limmt")
        try:
            config = PAEConfig.model_validate(payload["config"])
            features = int(payload["features"])
            mean, std = (payload[key].detach().cpu().numpy() for key in ("mean", "std"))
            losses = [float(value) for value in payload["losses"]]
            if mean.shape != (features,) or std.shape != (features,) or not losses:
                raise ValueError(f"normalisation of shape {mean.shape}, {std.shape} and {len(losses)} losses for "
                                 f"{features} features")
            model = _build_model(config, features)
            model.load_state_dict(payload["state_dict"])
        except (KeyError, TypeError, ValueError, AttributeError, RuntimeError) as error:
            # ValidationError is a ValueError; load_state_dict raises RuntimeError on missing or misshapen weights.
            reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
            raise PAECheckpointError(path, f"corrupt PAE checkpoint: {reason}") from None
        return cls(config, model.to(map_location), mean, std, losses, hashlib.sha256(data).hexdigest())


def _check_windows(windows: np.ndarray, features: int | None, frames: int) -> np.ndarray:
    """``windows`` as an (N, C, T) array, not copied, checked against C (when given) and T."""
    windows = np.asarray(windows)
    if windows.ndim != 3 or windows.shape[2] != frames or (features is not None and windows.shape[1] != features):
        expected = f"(N, {features if features is not None else 'C'}, {frames})"
        raise ValueError(f"PAE windows must be {expected} (windows, features, frames), got shape {windows.shape}")
    return windows


def _batch(rows: np.ndarray, device: torch.device) -> torch.Tensor:
    # A copy of the rows only, as float32, so neither a float64 nor a read-only (memory-mapped) training set is
    # ever copied whole.
    return torch.from_numpy(np.array(rows, dtype=np.float32)).to(device)


def _build_model(config: PAEConfig, features: int) -> PeriodicAutoencoder:
    return PeriodicAutoencoder(features, config.frames, config.window_s, config.channels, config.width(features),
                               config.kernel)


def _resolve_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    device = torch.device(name)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise LimmtError(f"PAE device {name!r}: CUDA is not available here; use auto or cpu")
    return device


def _normalisation(windows: np.ndarray, std_floor: float) -> tuple[np.ndarray, np.ndarray]:
    """(C,) float32 mean and floored standard deviation of (N, C, T) windows over windows and frames, accumulated
    in float64 chunk by chunk."""
    count = windows.shape[0] * windows.shape[2]
    total = np.zeros(windows.shape[1])
    for start in range(0, len(windows), STATS_CHUNK):
        total += windows[start:start + STATS_CHUNK].sum(axis=(0, 2), dtype=np.float64)
    mean = total / count
    squares = np.zeros_like(mean)
    for start in range(0, len(windows), STATS_CHUNK):  # a second pass: no cancellation for features far from 0
        chunk = windows[start:start + STATS_CHUNK].astype(np.float64)
        squares += np.square(chunk - mean[:, None]).sum(axis=(0, 2))
    if not (np.isfinite(mean).all() and np.isfinite(squares).all()):
        raise ValueError("PAE training windows hold non-finite values")
    std = np.maximum(np.sqrt(squares / count), std_floor)
    return mean.astype(np.float32), std.astype(np.float32)


@contextmanager
def _reproducible() -> Iterator[None]:
    """Deterministic kernels inside; the caller's CPU random state, deterministic-algorithm and cuDNN settings put
    back afterwards. (The thread count is left alone: it changes float sums, so the same machine means the same
    thread count as well.)"""
    enabled = torch.are_deterministic_algorithms_enabled()
    warn_only = torch.is_deterministic_algorithms_warn_only_enabled()
    cudnn = torch.backends.cudnn.deterministic, torch.backends.cudnn.benchmark
    # Only the CPU generator is drawn from (the model is initialised on the CPU), so only it is forked.
    with torch.random.fork_rng(devices=[]):
        try:
            # warn_only: an operation without a deterministic kernel warns rather than stopping the training.
            torch.use_deterministic_algorithms(True, warn_only=True)
            torch.backends.cudnn.deterministic, torch.backends.cudnn.benchmark = True, False
            yield
        finally:
            torch.use_deterministic_algorithms(enabled, warn_only=warn_only)
            torch.backends.cudnn.deterministic, torch.backends.cudnn.benchmark = cudnn


def train_pae(windows: np.ndarray, config: PAEConfig, on_epoch: Callable[[int, float], None] | None = None,
              on_batch: Callable[[int, int, float], None] | None = None) -> TrainedPAE:
    """Train a Periodic Autoencoder on (N, C, T) windows of raw features (T = ``config.frames``).

    The per-feature normalisation is fitted on ``windows``; then AdamW on the MSE between the normalised windows
    and their reconstruction, the learning rate annealed by cosine from ``learning_rate`` to 0 over
    ``restart_period`` epochs and restarted, each cycle ``restart_mult`` times longer than the last (updated every
    batch). The seed fixes the initial weights and the order of the batches, so equal windows, settings and
    machine give an equal model on the CPU; the caller's random state and torch settings are left as they were.

    Args:
        windows: (N, C, T) raw features, N ≥ 1, any float dtype; read batch by batch, so it may be a memory map.
        config: the settings.
        on_epoch: called after each epoch with the epochs done (1 .. epochs) and the epoch's mean loss.
        on_batch: called after each batch with the batches done (1 .. total), the total (epochs × batches per
            epoch) and the batch's loss.

    Returns:
        The trained model, on the CPU, in eval mode.
    """
    windows = _check_windows(windows, None, config.frames)
    if not len(windows):
        raise ValueError("train_pae needs at least one window")
    device = _resolve_device(config.device)
    mean, std = _normalisation(windows, config.std_floor)
    mean_t, std_t = (torch.from_numpy(v)[:, None].to(device) for v in (mean, std))
    batches = math.ceil(len(windows) / config.batch_size)
    losses: list[float] = []
    with _reproducible():
        torch.default_generator.manual_seed(config.seed)  # the initial weights; not the CUDA generators
        model = _build_model(config, windows.shape[1]).to(device).train()
        order = torch.Generator().manual_seed(config.seed)
        optimizer = torch.optim.AdamW(model.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay)
        scheduler = torch.optim.lr_scheduler.CosineAnnealingWarmRestarts(
            optimizer, T_0=config.restart_period * batches, T_mult=config.restart_mult)
        for epoch in range(config.epochs):
            permutation = torch.randperm(len(windows), generator=order).numpy()
            total = 0.0
            for batch in range(batches):
                # Sorted, since a memory-mapped training set reads its rows faster in order.
                rows = np.sort(permutation[batch * config.batch_size:(batch + 1) * config.batch_size])
                target = (_batch(windows[rows], device) - mean_t) / std_t
                reconstruction, _ = model(target)
                loss = nn.functional.mse_loss(reconstruction, target)
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                optimizer.step()
                scheduler.step()
                value = loss.item()
                total += value * len(rows)
                if on_batch is not None:
                    on_batch(epoch * batches + batch + 1, config.epochs * batches, value)
            losses.append(total / len(windows))
            if on_epoch is not None:
                on_epoch(epoch + 1, losses[-1])
    return TrainedPAE(config, model.cpu(), mean, std, losses)
