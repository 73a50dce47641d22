"""Feeding a byte stream to a framer in pieces cut at chosen points."""


def feed_in_chunks(framer, data, cuts):
    """Every packet `framer` returns for `data` fed in pieces cut at `cuts` (each taken modulo the length + 1)."""
    out = []
    points = sorted({c % (len(data) + 1) for c in cuts})
    start = 0
    for point in points + [len(data)]:
        out += framer.feed(data[start:point])
        start = point
    return out
