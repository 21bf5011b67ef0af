//! Runtime of the paper's loop: observer (31) with injection (19), controller (34), plant (1).
// TODO(runtime helper).
