"""The identification commands: ``armctl excite`` (``excite``) designs the trajectory to
record, ``armctl identify`` (``identify``) fits and validates a model on the recordings."""
