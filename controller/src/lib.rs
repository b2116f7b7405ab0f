//! Energy-level-set controller, hybrid simulator, LQR and the gain checks of Theorem 2.
