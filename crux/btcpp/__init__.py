"""BehaviorTree.CPP 4 and Groot2: the XML a compiled tree exports to (`export`), reading such
XML back into a tree file (`import_`), the node mapping both share (`mapping`), the bounded
XML reader with line numbers (`safe_xml`) and Groot2's `.btlog` trace (`btlog`).
docs/trees.md, "BehaviorTree.CPP and Groot2", is the reference."""
