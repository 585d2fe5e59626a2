(I (* R A) (U C) (* (- R P) 88))
