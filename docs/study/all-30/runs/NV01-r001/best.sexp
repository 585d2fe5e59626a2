(U (U (U (U (U (U (U (I (I (* R P) R (U (U (U (I P (+ P A) 5))))) (I (+ P A) (I A (I (+ P A) (U (U (I (+ P A) (+ P (+ P A)) 5))) 5) 20) (* R P)) 5))))))))
