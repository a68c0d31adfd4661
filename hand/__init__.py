"""Barrett BH8-262 hand geometry and the hand-driver protocol (numpy and scipy only)."""

from hand.barrett import BarrettHand, FingerPaths
from hand.driver import HandDriver

__all__ = ["BarrettHand", "FingerPaths", "HandDriver"]
