tree: evil_object
root: !!python/object:subprocess.Popen {args: [touch, /tmp/crux_pwned]}
