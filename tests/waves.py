"""Helpers of the wave tests: the crest of a gauge record."""
import numpy as np


def crest(time: np.ndarray, eta: np.ndarray) -> tuple[float, float]:
    """Height and time of the largest elevation, refined by the parabola through the three samples around it."""
    k = int(np.nanargmax(eta))
    if 0 < k < eta.size - 1:
        y0, y1, y2 = eta[k - 1], eta[k], eta[k + 1]
        denominator = y0 - 2 * y1 + y2
        if denominator < 0:
            shift = 0.5 * (y0 - y2) / denominator  # in samples, within (-1/2, 1/2)
            step = 0.5 * (time[k + 1] - time[k - 1])
            return float(y1 - 0.25 * (y0 - y2) * shift), float(time[k] + shift * step)
    return float(eta[k]), float(time[k])
