"""Rerun views of a run.

* :mod:`.rerun_log` — the recording defined once: entities, series, blueprint, messages → samples
* :mod:`.cli` — ``./dp view``: a bag as a Rerun recording (the live view is ``nodes.rerun_node``)
"""
