(I (I (I (I (S (U (I (* P 98) (I V (/ 22 R) (U (U (I C C C)))) (U (I (I C V 47) V C))))) P (I V (I C C C) (U (S (* (* P 98) P))))) V 47) V C) (U (/ R P)) (/ 22 R))
