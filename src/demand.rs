//! The force demand of a drive cycle (the paper's Fig. 8 method).
