tree: rootless
description: no root node at all
