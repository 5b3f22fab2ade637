variant: star_globstar
substitute:
  "*/**": succeed
