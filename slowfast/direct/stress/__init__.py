"""Fuzzing the direct simulation: a checking build of every kernel, hard initial states,
reproducers (``slowfast stress``, ``slowfast direct --replay``)."""
