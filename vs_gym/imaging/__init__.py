"""Everything that makes or reads images (modules are imported on their own; this package imports nothing):

* :mod:`vs_gym.imaging.sim_scene`: the PyBullet simulation scene (table, target bodies, obstacles; ray tests);
* :mod:`vs_gym.imaging.render_scene`: the render-only scene the camera image is drawn from;
* :mod:`vs_gym.imaging.raycast`: analytic ray casting of balls and discs into an image;
* :mod:`vs_gym.imaging.camera_sensor`: the eye-in-hand camera as a sensor (image, measured features);
* :mod:`vs_gym.imaging.blob_measurement`: colour segmentation, blob centroids and moments.
"""
