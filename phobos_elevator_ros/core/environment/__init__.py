"""The Mars-Phobos system: constants, the eccentric orbit, the rotating frame's terms."""
