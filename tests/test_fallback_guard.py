"""tests/fallback_guard.py: the suite stops, saying why and what to do, where the compiled extension cannot be
imported, unless the fallback is asked for."""

import fallback_guard


def test_the_suite_refuses_the_fallback_unless_asked():
    error = ImportError("No module named 'auvsim.core._core'")
    message = fallback_guard.refusal(error, environ={})
    assert "No module named 'auvsim.core._core'" in message and "AUVSIM_TESTS_ON_CASADI=1" in message
    assert "pip install --no-build-isolation -e ." in message
    assert fallback_guard.refusal(error, environ={"AUVSIM_TESTS_ON_CASADI": "1"}) is None
    assert fallback_guard.refusal(None, environ={}) is None


def test_this_session_has_the_compiled_extension():
    assert fallback_guard.compiled_error() is None
