"""Who produced a derived column or selection: plugin name, version and a hash of its configuration."""

from __future__ import annotations

import hashlib
import json
from typing import Any

from pydantic import BaseModel, ConfigDict, computed_field


def config_hash(config: dict[str, Any]) -> str:
    """A short, order-independent hash of a JSON-serialisable configuration."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class Producer(BaseModel):
    """The stamp every derived column and selection carries in its attributes."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    version: str
    config: dict[str, Any] = {}

    @computed_field  # type: ignore[prop-decorator]
    @property
    def config_hash(self) -> str:
        return config_hash(self.config)
