"""The settings of the Periodic Autoencoder (``limmt.stages.embed.pae``), apart from the network so that validating a
spec does not import torch."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


class PAEConfig(BaseModel):
    """Settings of the Periodic Autoencoder and its training.

    The window and k are the paper's; the optimiser, weight decay and restart schedule are the DeepPhase
    reference's. The rate, kernel, width, epochs and batch size are sized so that 11,000 windows of
    64 features train within three minutes on two CPU cores (measured: 112 s, about 11 s an epoch; 20 s an epoch
    with whole-window kernels) while the frequencies are still learnt.
    """

    model_config = ConfigDict(extra="forbid")

    window_s: float = Field(4.0, gt=0, description="s: the span of a window, first frame to last (paper: 4 s)")
    rate_hz: float = Field(
        15.0, gt=0,
        description="Hz: the embedding rate, which features are resampled to before windowing. window_s·rate_hz "
                    "must be an even whole number, so a window has an odd T = window_s·rate_hz + 1 frames. 15 Hz "
                    "resolves motion up to 7.5 Hz (Nyquist) at a quarter of the cost of 30 Hz.")
    channels: int = Field(8, ge=1, description="k, the latent curves; the embedding has 2k numbers (paper: 8)")
    hidden: int | None = Field(
        None, ge=1,
        description="width of the encoder's and decoder's middle layer; None: C // 3 for C input features, at "
                    "least k (the reference's C/3)")
    kernel_s: float | None = Field(
        2.0, gt=0,
        description="s: span of every convolution kernel; kernel_s·rate_hz must be an even whole number (odd "
                    "kernels keep the window length). None: the whole window, as in the reference, at about twice "
                    "the cost")
    stride_s: float = Field(
        0.5, gt=0,
        description="s: hop between the starts of consecutive training windows, for the caller that cuts them; "
                    "rounded to whole frames (``stride``)")
    epochs: int = Field(
        10, ge=1,
        description="passes over the training windows; best where a cosine cycle ends (10, 30, 70 with the default "
                    "restarts), so that training stops at a low learning rate")
    batch_size: int = Field(32, ge=1, description="windows per optimiser step")
    learning_rate: float = Field(
        1e-3, gt=0,
        description="AdamW's peak learning rate, at each cosine restart. The reference's 1e-4 suits its long runs; "
                    "in 10 epochs 1e-3 halves the loss on the synthetic corpus (0.24 against 0.41) and ranks clips "
                    "by amplitude at Spearman 0.95 rather than 0.84")
    weight_decay: float = Field(1e-4, ge=0, description="AdamW's decoupled weight decay")
    restart_period: int = Field(10, ge=1, description="epochs of the first cosine annealing cycle")
    restart_mult: int = Field(2, ge=1, description="factor by which each cosine cycle is longer than the one before")
    std_floor: float = Field(
        1e-3, gt=0,
        description="feature units: floor of a feature's standard deviation in the normalisation, so a feature "
                    "that barely moves (a locked joint) is not blown up into noise")
    seed: int = Field(0, ge=0, description="seeds the initial weights and the shuffling")
    device: str = Field("auto", description="torch device to train on; auto: CUDA when available, else the CPU")

    @field_validator("device")
    @classmethod
    def _known_device(cls, value: str) -> str:
        if value != "auto":
            import torch  # here, not at the top: reading a spec must not cost torch's import

            try:
                torch.device(value)
            except RuntimeError as error:
                raise ValueError(f"not a torch device ({error}); use auto, cpu, cuda or cuda:<index>") from None
        return value

    @model_validator(mode="after")
    def _odd_frames(self) -> PAEConfig:
        # Same-length convolutions pad (K−1)/2 frames on each side, which needs odd K and odd T, and an odd T puts
        # a frame on the window centre, where t = 0 and the phase is measured.
        _odd_span(self.window_s, self.rate_hz, "window_s")
        if self.kernel_s is not None:
            _odd_span(self.kernel_s, self.rate_hz, "kernel_s")
            if self.kernel_s > self.window_s:
                raise ValueError(f"kernel_s {self.kernel_s:g} s is longer than the window ({self.window_s:g} s)")
        return self

    @property
    def frames(self) -> int:
        """T, the frames of a window."""
        return round(self.window_s * self.rate_hz) + 1

    @property
    def kernel(self) -> int:
        """K, the frames of a convolution kernel (odd)."""
        return self.frames if self.kernel_s is None else round(self.kernel_s * self.rate_hz) + 1

    @property
    def stride(self) -> int:
        """The hop between training windows, in frames (at least 1)."""
        return max(1, round(self.stride_s * self.rate_hz))

    def width(self, features: int) -> int:
        """The middle layer's width for C = ``features`` input features."""
        return self.hidden if self.hidden is not None else max(self.channels, features // 3)


def _odd_span(span_s: float, rate_hz: float, name: str) -> None:
    steps = span_s * rate_hz
    if abs(steps - round(steps)) > 1e-6 or round(steps) % 2:
        raise ValueError(
            f"{name} · rate_hz = {span_s:g} s × {rate_hz:g} Hz = {steps:g} frame steps; it must be an even whole "
            f"number, so that the span has an odd number of frames (steps + 1): convolutions keep the length only "
            f"for odd kernels and windows, and the window's middle frame is its time origin")
