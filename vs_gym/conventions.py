"""Conventions used everywhere in vs-gym: the page is ``docs/conventions.md`` (the one page to read first).

This module holds no code; it points to that page, which is the source. In short:

Frames
    Camera frame: origin at the pinhole, **z forward**, **x right**, **y down** (OpenCV, both seed papers). Target
    frame ``o``: for a planar face its z axis is the face normal pointing *into* the body (seed 000 §2.1, SPEC I.1),
    so the face is seen when ``T . r3 > 0``. Poses ``aTb`` map frame-``b`` coordinates to frame ``a``
    (``p_a = aTb @ p_b``); the task pose is ``cTo``. The conversion to PyBullet's OpenGL matrices is done only in
    :meth:`vs_gym.camera.Camera.opengl_view_matrix` and :meth:`vs_gym.camera.Camera.opengl_projection_matrix`.

Units
    Metres, radians, seconds, pixels. Normalised coordinates ``x = (u - cx) / fx``, ``y = (v - cy) / fy``; pixel
    ``(0, 0)`` is the centre of the top-left pixel, ``u`` to the right, ``v`` down.

Twists
    ``xi = (v, w)`` in the current camera frame: ``wTc <- wTc @ exp(xi^ dt)``, ``cTo <- exp(-xi^ dt) @ cTo``
    (SPEC I.8, case 2).

Features and interaction matrices
    ``s_dot = L @ xi`` (SPEC II.5). Moments are Chaumette's area-normalised centred ``n_ij``; seed 001 uses
    ``4 n_ij`` (SPEC II.3, AMB-001-3). Feature vectors: points ``[x1, y1, ...]``; circle with a marked point
    ``[xg, yg, n20, n11, n02, xm, ym]``; spheres ``[xg, yg, a]`` each, ``a = (n20 + n02) / 2`` (seed 001 eq. (9)
    uses ``(mu20 + mu02) / 2 = 4 a``). Pixel versions (the pixel affine): ``x -> fx x + cx``, ``y -> fy y + cy``,
    ``n20 -> fx^2 n20``, ``n11 -> fx fy n11``, ``n02 -> fy^2 n02``, ``a -> fx fy a``.

Key points and pixel error
    Points; an ellipse's centroid and its four bounding-box tangency points; the marker. ``feature_error_px`` is the
    largest pixel distance between corresponding current and goal key points; success (v1) is
    ``feature_error_px < success_threshold_px`` for ``success_hold_steps`` consecutive steps.
"""
