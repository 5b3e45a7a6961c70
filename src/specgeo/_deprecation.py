"""Deprecation aliases for renamed keywords and for options that became keyword-only.

One decorator, :func:`deprecated_signature`, serves every public function whose signature
changed for the code contract (``docs/contract.md``): the old spelling keeps working for one
release with a :class:`DeprecationWarning`, and ``inspect.signature`` shows only the new
one.  The aliases are recorded on the wrapper as ``__deprecated_aliases__`` (old → new) and
``__deprecated_positional__`` so that the contract test can check them.
"""

from __future__ import annotations

import functools
import inspect
import warnings

_POSITIONAL = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)


def _warn(message: str) -> None:
    # stacklevel 3: the caller of the decorated function, not the wrapper
    warnings.warn(message, DeprecationWarning, stacklevel=3)


def deprecated_signature(*, renamed: dict[str, str] | None = None,
                         keyword_only: tuple[str, ...] = ()):
    """Decorate a function (or ``__init__``) whose keywords were renamed or whose options
    became keyword-only.

    Parameters
    ----------
    renamed : dict, optional
        ``{old: new}``: a call with keyword ``old`` warns and passes it as ``new``; giving
        both is a ``TypeError``.  Every ``new`` must be a parameter of the function.
    keyword_only : tuple of str
        Keyword-only parameters that used to be positional, in their old order after the
        positional ones: surplus positional arguments are bound to them, with a warning.

    Returns
    -------
    callable
        The decorator.
    """
    renamed = dict(renamed or {})
    keyword_only = tuple(keyword_only)

    def decorate(func):
        sig = inspect.signature(func)
        params = sig.parameters
        for old, new in renamed.items():
            if new not in params or old in params:
                raise AssertionError(f"{func.__qualname__}: bad rename {old!r} → {new!r}")
        for name in keyword_only:
            if name not in params or params[name].kind is not inspect.Parameter.KEYWORD_ONLY:
                raise AssertionError(f"{func.__qualname__}: {name!r} is not keyword-only")
        n_positional = sum(p.kind in _POSITIONAL for p in params.values())
        name = func.__qualname__.removesuffix(".__init__")

        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            if len(args) <= n_positional and (not renamed or renamed.keys().isdisjoint(kwargs)):
                return func(*args, **kwargs)        # the new spelling: no extra work
            if len(args) > n_positional and keyword_only:
                extra = args[n_positional:]
                if len(extra) > len(keyword_only):
                    raise TypeError(f"{name}() takes at most "
                                    f"{n_positional + len(keyword_only)} positional arguments")
                moved = keyword_only[:len(extra)]
                for key, value in zip(moved, extra):
                    if key in kwargs:
                        raise TypeError(f"{name}() got multiple values for argument {key!r}")
                    kwargs[key] = value
                args = args[:n_positional]
                _warn(f"{name}: passing {', '.join(moved)} by position is deprecated; "
                      "pass them by keyword")
            for old, new in renamed.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{name}() got both {old!r} (deprecated) and {new!r}")
                    kwargs[new] = kwargs.pop(old)
                    _warn(f"{name}: keyword {old!r} is deprecated, use {new!r}")
            return func(*args, **kwargs)

        wrapper.__deprecated_aliases__ = dict(renamed)
        wrapper.__deprecated_positional__ = keyword_only
        return wrapper

    return decorate
