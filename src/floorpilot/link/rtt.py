"""Round-trip time and retransmission timeout, estimated as in RFC 6298 (Jacobson/Karels)."""

from __future__ import annotations

__all__ = ["RttEstimator"]


class RttEstimator:
    """Smoothed round trip and its variation; RTO = SRTT + 4·RTTVAR, clamped.

    Feed it only round trips of frames sent once (Karn's rule): a reply to a retransmitted
    frame cannot tell which copy it answers. Until the first sample, RTO is `initial_s`.
    """

    def __init__(self, initial_s: float, min_s: float, max_s: float) -> None:
        self.min_s, self.max_s = min_s, max_s
        self.rto_s = initial_s
        self.last_s: float | None = None
        self.smoothed_s: float | None = None
        self.variation_s = 0.0
        self.samples = 0

    def sample(self, rtt_s: float) -> None:
        self.last_s = rtt_s
        self.samples += 1
        if self.smoothed_s is None:
            self.smoothed_s, self.variation_s = rtt_s, rtt_s / 2
        else:
            self.variation_s = 0.75 * self.variation_s + 0.25 * abs(self.smoothed_s - rtt_s)
            self.smoothed_s = 0.875 * self.smoothed_s + 0.125 * rtt_s
        rto_s = self.smoothed_s + 4 * self.variation_s
        self.rto_s = min(max(rto_s, self.min_s), self.max_s)
