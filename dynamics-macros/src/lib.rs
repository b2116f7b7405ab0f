//! Proc-macro front end for dynamics-gen.
