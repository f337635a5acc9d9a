//! Euler–Bernoulli beam span. (in progress)
