"""Estimated list prices, so a run can report what its model calls would cost.

USD per million tokens (input, output), from the providers' public price pages at the
time of writing; they change, so these are estimates. Unknown models (local servers,
new releases) are unpriced: their cost is ``None``, never a made-up number.
"""

from __future__ import annotations

PRICES_PER_MTOK: dict[str, tuple[float, float]] = {
    "gpt-4o": (2.50, 10.00),
    "gpt-4o-mini": (0.15, 0.60),
    "gpt-4.1": (2.00, 8.00),
    "gpt-4.1-mini": (0.40, 1.60),
    "gpt-4.1-nano": (0.10, 0.40),
    "gpt-5": (1.25, 10.00),
    "gpt-5-mini": (0.25, 2.00),
    "gemini-2.5-pro": (1.25, 10.00),
    "gemini-2.5-flash": (0.30, 2.50),
    "gemini-2.5-flash-lite": (0.10, 0.40),
    "gemini-2.0-flash": (0.10, 0.40),
}


def estimate_cost(backend: str, model: str, input_tokens: int, output_tokens: int) -> float | None:
    """Cost of one call in USD; 0 for the heuristic, ``None`` when the model is unpriced.

    Dated snapshots (``gpt-4o-2024-08-06``) are priced as their family; the longest
    matching family name wins so ``gpt-4o-mini-...`` is not priced as ``gpt-4o``.
    """
    if backend == "heuristic":
        return 0.0
    families = [name for name in PRICES_PER_MTOK if model == name or model.startswith(name + "-")]
    if not families:
        return None
    price_in, price_out = PRICES_PER_MTOK[max(families, key=len)]
    return (input_tokens * price_in + output_tokens * price_out) / 1e6
