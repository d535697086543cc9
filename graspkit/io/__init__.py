"""Input/output safety: bounded inputs (:mod:`.limits`), safe output files (:mod:`.output`),
text that cannot inject into Markdown, CSV or terminals (:mod:`.sanitize`), and the bounded YAML
reader (:mod:`.yaml_reader`)."""
