variant: evil
task: !!python/object/apply:os.system ["touch /tmp/crux_pwned"]
