tree: skipped
root:
  precondition:
    when: "{holding}"
    otherwise: skipped
    child: {release: {}}
