"""bodypad: body-worn IMU sensors as a game controller.

The method follows Kasthuri Arachchi et al., "Motion Tracking by Sensors for Real-time Human
Skeleton Animation", Int. J. on Advances in ICT for Emerging Regions, 2016.
"""

__version__ = "0.1.0"
