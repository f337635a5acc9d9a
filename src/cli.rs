//! `tbis run`. (in progress)
