"""Vision on real-life effects: region mixtures, depth cue, contour repair, tracking."""
