tree: bool_yes_attempts
root:
  retry:
    attempts: yes
    child: {release: {}}
