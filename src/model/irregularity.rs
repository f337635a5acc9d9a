//! Rail irregularity (paper Eqs. 61–63). (in progress)
