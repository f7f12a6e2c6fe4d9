"""Spool valve metering lands (4-way spool of the EHSA; seed sec. 5 and [5])."""

from .smooth import smooth_positive


def land_area(width, opening, lap, smoothing):
    """Flow area [m^2] of one metering land.

    Notes
    -----
    .. math:: A = w\\,\\max(0,\\ s - \\ell)

    with ``s`` the spool displacement in the land's opening direction and ``lap`` the
    overlap (> 0 overlapped, < 0 underlapped, 0 critically centred). The ``max`` is the
    smooth one of :func:`~plants.elements.smooth.smooth_positive`, so a closed land
    keeps an area ``w * smoothing / 2``: an equivalent underlap of ``smoothing / 2``.

    Parameters
    ----------
    width : float
        Port width (area gradient) [m].
    opening : float or SX
        Spool displacement in the opening direction [m].
    lap : float
        [m].
    smoothing : float
        [m], a fraction of a micrometre.
    """
    return width * smooth_positive(opening - lap, smoothing)


def four_way_land_areas(spool_position, width, lap, smoothing):
    """Areas [m^2] of the four lands of a 4-way spool: ``(P->A, A->T, P->B, B->T)``.

    Positive ``spool_position`` opens P->A and B->T (the piston extends); negative opens
    P->B and A->T. All four lands share ``width`` and ``lap`` (a symmetric spool).
    """
    a_open = land_area(width, spool_position, lap, smoothing)
    b_open = land_area(width, -spool_position, lap, smoothing)
    return a_open, b_open, b_open, a_open
