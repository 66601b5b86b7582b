"""The ``ubet`` command line: the top layer, the one package that imports ``ubet`` (physics and
readers), ``calib`` and ``surrogates`` together. :mod:`ubetcli.main` holds the commands,
:mod:`ubetcli.compose` what needs both calib and surrogates."""
