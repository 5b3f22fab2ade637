tree: tag_int
root:
  retry:
    attempts: !!int "three"
    child: {release: {}}
