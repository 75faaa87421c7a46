//! Drive cycles: reading and statistics.
