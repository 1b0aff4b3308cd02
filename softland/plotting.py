"""What the figures share: one colour per row of a figure, in the order the figure lists its rows."""


def row_colours(names) -> dict:
    """One colour per row: tab20's ten strong colours, then its ten light ones (matplotlib's
    default cycle repeats after ten rows)."""
    import matplotlib

    tab20 = matplotlib.colormaps["tab20"]
    return {name: tab20((2 * i) % 20 + (2 * i) // 20) for i, name in enumerate(names)}
