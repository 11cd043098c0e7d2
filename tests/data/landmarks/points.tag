MNI Tag Point File
Volumes = 1;
% RAS millimetres, as MINC world coordinates
% second row carries weight, structure id and patient id

Points =
 -1.5 2.25 3 "nasion"
 10 -20.5 -30.125 1 2 3 "bregma"
 -0.001 0 100 "lambda";
