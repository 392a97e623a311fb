//! Force models added to each step.
