"""The bound on every Python test (tests/python, tests/platforms): pytest-timeout, configured in
pytest.ini. Its thread method dumps the stacks and ends the session without naming the test
that ran out of time; this timer names it first."""

import threading

import pytest
import pytest_timeout


@pytest.hookimpl(tryfirst=True)
def pytest_timeout_set_timer(item, settings):
    if settings.method != "thread":
        return None  # the signal method fails the test itself, under its name

    def expire():
        if not settings.disable_debugger_detection and pytest_timeout.is_debugging():
            return
        capman = item.config.pluginmanager.getplugin("capturemanager")
        if capman:
            capman.suspend_global_capture(in_=True)
        item.config.get_terminal_writer().line(
            f"\nTIMEOUT: {item.nodeid} ran longer than {settings.timeout:g} s (pytest-timeout)", red=True, bold=True)
        pytest_timeout.timeout_timer(item, settings)  # the stacks of every thread, then os._exit(1)

    timer = threading.Timer(settings.timeout, expire)
    timer.name = f"pytest-timeout {item.nodeid}"
    timer.daemon = True

    def cancel():
        timer.cancel()
        timer.join()

    item.cancel_timeout = cancel
    timer.start()
    return True
