"""Emulators of the stand's equipment for tests and the ``stand-emulated`` profile, serving on
127.0.0.1 only: a QTM real-time protocol server (:mod:`.qtm_server`), a Modbus ACS with drives
behind it (:mod:`.acs_server`), both threads of :mod:`.server_thread`, and the emulated stand that
puts the vessel behind them (:mod:`.stand`)."""
