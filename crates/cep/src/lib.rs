//! Composable Energy Policies: energies, task maps, the energy tree and the stochastic-search optimiser (filled by the cep issue).
