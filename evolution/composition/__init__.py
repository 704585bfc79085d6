"""Composition: evolved behaviours run in sequence by rules on sensed quantities or by an evolved
arbiter (``compose``, with its device kernels in ``kernels``), the arbiter's evolution
(``arbiter``, its network in ``arbiter_net``) and the tuning of one behaviour inside its sequence
(``tune``). The shipped compositions are in ``evolution/compositions/``."""
