//! Reissner–Mindlin plate span by RPIM. (in progress)
