"""See the arm move: trajectory files drawn by the model's forward kinematics.

- :mod:`~sim.animation.scene`: frame times, the chain at each frame, one panel per run;
- :mod:`~sim.animation.writers`: GIF (Pillow), MP4 (ffmpeg), a self-contained HTML player.
"""
