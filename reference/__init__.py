"""The Mitsuba 3.9.1 reference images penumbra is tested against (NAME.exr,
NAME.var.exr, NAME.json) and the module that renders them, reference.render
(`python3 -m reference.render --help`; see reference/README.md)."""
