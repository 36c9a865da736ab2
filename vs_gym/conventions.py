"""Conventions used everywhere in vs-gym (the one page to read first).

Frames
    * Camera frame: origin at the pinhole, **z forward** (optical axis, into the scene), **x right**, **y down**.
      This is the computer-vision (OpenCV) convention used by both seed papers.
    * Target frame ``o``: attached to the target body. For a planar face its z axis is the face normal pointing
      *into* the body (seed 000, section 2.1; SPEC I.1), so the face is seen when ``T . r3 > 0``.
    * Poses are 4x4 homogeneous matrices named ``aTb``: they map coordinates in frame ``b`` to frame ``a``
      (``p_a = aTb @ p_b``). The relative pose the task is about is ``cTo`` (target in camera coordinates).
    * PyBullet's OpenGL camera looks along -z with y up. The conversion to PyBullet's view/projection matrices is
      done in exactly one place: :func:`vs_gym.camera.Camera.opengl_view_matrix` and
      :func:`vs_gym.camera.Camera.opengl_projection_matrix`.

Units
    Metres, radians, seconds, pixels. Normalised image coordinates are ``x = (u - cx) / fx``, ``y = (v - cy) / fy``.
    Pixel ``(0, 0)`` is the centre of the top-left pixel; ``u`` grows to the right, ``v`` downwards.

Twists
    A camera twist is ``xi = (v, w)``: linear velocity first, then angular velocity, both expressed in the
    **current camera frame**. The camera moves as ``wTc(t + dt) = wTc(t) @ exp(xi^ dt)`` and therefore the target
    pose in the camera frame as ``cTo(t + dt) = exp(-xi^ dt) @ cTo(t)`` (SPEC I.8, case 2).

Features and interaction matrices
    A feature vector ``s`` (in normalised image coordinates) changes as ``s_dot = L(s, ...) @ xi`` for a static
    target (SPEC II.5, Chaumette 1998/2004). Ellipse moments are the area-normalised centred moments
    ``n_ij = mu_ij / area`` of Chaumette; seed paper 001 uses ``4 n_ij`` (SPEC II.3, AMB-001-3).

Feature vectors
    * points (``PointsFace``): ``[x1, y1, ..., xN, yN]``.
    * circle with a marked point (``CirclePoint``): ``[xg, yg, n20, n11, n02, xm, ym]``.
    * spheres (``ThreeSpheres``): per sphere ``[xg, yg, a]`` with ``a = (n20 + n02) / 2`` (paper 001 eq. (9) uses
      ``(mu20 + mu02) / 2 = 4 a``).
    Pixel versions (``info["features_px"]``): ``x -> fx x + cx``, ``y -> fy y + cy``, ``n20 -> fx^2 n20``,
    ``n11 -> fx fy n11``, ``n02 -> fy^2 n02``, ``a -> fx fy a``.

Key points and pixel error
    Every feature block defines image *key points*: the points themselves; for an ellipse its centroid and the four
    points where it touches its axis-aligned bounding box. ``feature_error_px`` is the largest pixel distance
    between corresponding current and goal key points; success (v1) is ``feature_error_px < success_threshold_px``
    for ``success_hold_steps`` consecutive steps.
"""
