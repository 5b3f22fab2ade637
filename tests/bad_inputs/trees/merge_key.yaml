tree: merge
base: &base {height: 0.05}
root:
  retreat:
    <<: *base
    name: away
