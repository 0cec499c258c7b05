"""Emulators of the stand's equipment for tests and the ``stand-emulated`` profile, serving on
127.0.0.1 only: a QTM real-time protocol server (:mod:`.qtm_server`)."""
