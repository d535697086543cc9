"""Every text / Markdown / rich / JSON rendering of results: the analysis report (``analysis``),
modes, taxonomy, symbolic forms and batch tables.
"""
