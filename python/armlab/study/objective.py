"""The objective of a study: one dimensionless step-response cost (:class:`Objective`) that tuning
minimises and every sweep and Monte Carlo row reports in its ``objective`` column.

>>> from armlab.study.objective import Objective
>>> Objective.parse("settling=1,overshoot=2,aggregate=max").describe()
'1*settling + 2*overshoot (max over the joints that move)'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from armlab.errors import ArgumentError

__all__ = ["DEFAULT_WEIGHTS", "OBJECTIVE_TERMS", "Objective"]

#: The terms an :class:`Objective` can weigh, each a dimensionless number per joint that moves
#: (``W`` is the time from the step to the end of the run, s).
OBJECTIVE_TERMS: dict[str, str] = {
    "settling": "min(2 % settling time, W) / W (1 when the joint never settles)",
    "overshoot": "overshoot in % / 100 (a fraction of the step)",
    "steady_state": "|steady-state error| / |step|, at the end of the run",
    "saturation": "fraction of the samples at which the joint's effort is at its limit",
    "rise": "min(10-90 % rise time, W) / W",
    "effort": "RMS effort / effort limit (0 for a joint without a limit)",
    "tracking": "RMS tracking error / |step|",
}
_TERM_ALIASES = {"sse": "steady_state", "ss": "steady_state", "settle": "settling"}
DEFAULT_WEIGHTS = (
    ("settling", 1.0),
    ("overshoot", 1.0),
    ("steady_state", 1.0),
    ("saturation", 1.0),
)


@dataclass(frozen=True)
class Objective:
    """A step-response cost to minimise (dimensionless):

    ``J = sum_t w_t * A_i(term_t,i)``

    over the terms t of :data:`OBJECTIVE_TERMS` with weights ``w_t`` (default ``settling = 1``,
    ``overshoot = 1``, ``steady_state = 1``, ``saturation = 1``), where ``A_i`` is the mean
    (``aggregate="mean"``, the default) or the maximum (``"max"``) over the joints whose step is not
    zero. Every term is 0 for an ideal response: for example a joint that settles in 10 % of the time
    after the step, overshoots by 5 %, ends 1 % short and spends 2 % of the run at its effort limit
    contributes ``0.1 + 0.05 + 0.01 + 0.02``. A run that fails (diverges, or is not a valid
    controller) scores ``failure`` (1000). The efforts are always clamped to the model's effort
    limits in the simulation; the ``saturation`` term is how the objective keeps a design under them.

    ``Objective.parse("settling=1,overshoot=2,aggregate=max")`` reads the CLI form."""

    weights: tuple[tuple[str, float], ...] = DEFAULT_WEIGHTS
    aggregate: str = "mean"
    failure: float = 1000.0

    def __post_init__(self) -> None:
        clean = []
        for name, w in self.weights:
            term = _TERM_ALIASES.get(name, name)
            if term not in OBJECTIVE_TERMS:
                raise ArgumentError(
                    f"objective: unknown term {name!r}; terms: {', '.join(OBJECTIVE_TERMS)}"
                )
            w = float(w)
            if not math.isfinite(w) or w < 0:
                raise ArgumentError(f"objective: weight of {name!r} must be >= 0, got {w}")
            clean.append((term, w))
        if not clean or all(w == 0 for _, w in clean):
            raise ArgumentError("objective: give at least one term with a weight > 0")
        object.__setattr__(self, "weights", tuple(clean))
        if self.aggregate not in ("mean", "max"):
            raise ArgumentError(
                f"objective: aggregate must be 'mean' or 'max', got {self.aggregate!r}"
            )

    @classmethod
    def parse(cls, text: str | None) -> Objective:
        """``"settling=1,overshoot=1,steady_state=1,saturation=1"`` (any terms of
        :data:`OBJECTIVE_TERMS`, ``sse`` for ``steady_state``), optionally ``aggregate=max`` and
        ``failure=1000``; ``"default"`` or an empty text gives the default objective."""
        if text is None or text.strip() in ("", "default"):
            return cls()
        weights: list[tuple[str, float]] = []
        kw: dict[str, Any] = {}
        for part in text.replace(";", ",").split(","):
            part = part.strip()
            if not part:
                continue
            key, sep, value = part.partition("=")
            key = key.strip()
            if not sep:
                value = "1"
            if key == "aggregate":
                kw["aggregate"] = value.strip()
                continue
            try:
                v = float(value)
            except ValueError:
                raise ArgumentError(f"objective: {part!r}: expected TERM=WEIGHT") from None
            if key == "failure":
                kw["failure"] = v
            else:
                weights.append((key, v))
        return cls(tuple(weights) if weights else DEFAULT_WEIGHTS, **kw)

    def describe(self) -> str:
        """The objective as a formula, e.g. ``1*settling + 1*overshoot (mean over joints)``."""
        body = " + ".join(f"{w:g}*{t}" for t, w in self.weights if w)
        return f"{body} ({self.aggregate} over the joints that move)"

    def to_dict(self) -> dict[str, Any]:
        """The objective as a JSON-ready dict (what every chunk of a study receives)."""
        return {
            "weights": [list(p) for p in self.weights],
            "aggregate": self.aggregate,
            "failure": self.failure,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Objective:
        """The objective of :meth:`to_dict`'s dict."""
        return cls(tuple((str(t), float(w)) for t, w in d["weights"]), d["aggregate"], d["failure"])

    def terms(self, per_joint: Mapping[str, np.ndarray], active: np.ndarray) -> dict[str, float]:
        """Each weighted term aggregated over the ``active`` joints (bool (n,)): ``{term: value}``.
        ``per_joint`` maps term names to (n,) arrays (see :data:`OBJECTIVE_TERMS`)."""
        out = {}
        for t, _ in self.weights:
            v = np.asarray(per_joint[t], float)[active]
            if v.size == 0:
                out[t] = 0.0
            else:
                out[t] = float(v.max() if self.aggregate == "max" else v.mean())
        return out

    def value_of(self, terms: Mapping[str, float]) -> float:
        """``J`` from the aggregated terms (``failure`` when any is not finite)."""
        j = sum(w * terms[t] for t, w in self.weights)
        return float(j) if math.isfinite(j) else float(self.failure)
