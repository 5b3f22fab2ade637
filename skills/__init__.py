"""Robot capabilities with no py_trees in them; everything here talks to `skills.robot.Robot`."""
