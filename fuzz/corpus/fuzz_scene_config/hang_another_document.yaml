
  ,ath:: eoptimit:2