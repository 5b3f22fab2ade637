tree: tabs
root:
	sequence:
		children: []
