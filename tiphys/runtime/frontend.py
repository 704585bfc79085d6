"""Start-up: costs of Taichi 1.7's Python frontend that every process pays, removed.

Even with the offline cache warm, Taichi turns each kernel's Python source into its IR again in
every new process (the cache is looked up by that IR), inlining every ``ti.func`` at each call
site. For the step kernel that is ~850 call sites and ~60,000 AST nodes, and these cost more
than the translation itself:

- each inlined call re-reads its function's source through ``inspect`` (module lookup, file
  read, tokenizing): here the lines are kept per function, as nothing changes them within a
  process;
- each AST node gets a debug string with a caret diagram laid out by ``textwrap`` (only shown in
  a compile error's message): here it is the file, line and source line, without the carets;
- each inlined call also re-runs ``textwrap.fill`` on every source line and ``textwrap.dedent`` on
  the function (pure functions of the text): here their results are kept per text.

And one at import, before any kernel exists: every ``@ti.func`` and ``@ti.kernel`` asks whether it
is defined in a class body through ``inspect.getframeinfo``, which looks the frame's module up
among all the loaded ones (~200 decorators here); here the one line it needs is read from
``linecache`` and matched against Taichi's own patterns. ``import tiphys`` installs all of it.

The IR is the same either way, so the cached kernels are found and the numbers are identical
(tests/tiphys/test_frontend.py). Written against Taichi 1.7 (pyproject pins <1.8); where its
internals differ, nothing is changed.
"""

from __future__ import annotations

import functools
import linecache
import sys
import textwrap
import types

_done = False


def install() -> bool:
    """Apply all of them once per process; returns whether they are in place."""
    global _done
    if _done:
        return True
    try:
        from taichi.lang import kernel_impl
        from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext
        getsourcefile, getsourcelines = kernel_impl.getsourcefile, kernel_impl.getsourcelines
        ASTTransformerContext.get_pos_info  # noqa: B018 - present in the version this was written for
        class_line_patterns = kernel_impl._KERNEL_CLASS_STACKFRAME_STMT_RES
        kernel_impl._inside_class  # noqa: B018
    except (ImportError, AttributeError):
        return False

    def per_function(read):
        seen = {}  # keyed by code object: a redefined function gets its new source

        def cached(obj):
            key = getattr(obj, "__code__", None) or obj
            if key not in seen:
                seen[key] = read(obj)
            return seen[key]
        return cached

    lines = per_function(getsourcelines)

    def cached_sourcelines(obj):
        src, start = lines(obj)
        return list(src), start  # a copy each time: the kept one is never handed out

    def get_pos_info(self, node):
        return (f'File "{self.file}", line {node.lineno + self.lineno_offset}, in {self.func.func.__name__}:\n'
                f"{self.src[node.lineno - 1]}\n")

    def inside_class(level_of_class_stackframe):
        # the caller's frame is at the same depth as for Taichi's own _inside_class, which this
        # replaces; getframeinfo(frame)[3][0] is the frame's current line
        try:
            frame = sys._getframe(level_of_class_stackframe)
        except ValueError:
            return False
        line = linecache.getline(frame.f_code.co_filename, frame.f_lineno, frame.f_globals).strip()
        return any(pat.match(line) for pat in class_line_patterns)

    kernel_impl._inside_class = inside_class
    kernel_impl.textwrap = types.SimpleNamespace(fill=functools.lru_cache(maxsize=None)(textwrap.fill),
                                                 dedent=functools.lru_cache(maxsize=None)(textwrap.dedent))
    kernel_impl.getsourcefile = per_function(getsourcefile)
    kernel_impl.getsourcelines = cached_sourcelines
    ASTTransformerContext.get_pos_info = get_pos_info
    _done = True
    return True
