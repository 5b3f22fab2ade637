"""Task scenes: objects, randomisation and ground truth added to the cell."""
