# a tree name with a terminal escape in it (it is shown in traces and pages)
tree: "pick\e[2Jinsert"
root:
  retreat: {height: 0.05}
