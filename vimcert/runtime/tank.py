class EnergyTank: pass
