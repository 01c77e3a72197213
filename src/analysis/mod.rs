//! Analysis of a plate stiffness and a folded cell (paper Sec. 5.3, 6.1, 6.2).
