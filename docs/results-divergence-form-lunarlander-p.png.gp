# cosil plot: redraw with  gnuplot results-divergence-form-lunarlander-p.png.gp
set terminal pngcairo size 1680,358 font "DejaVu Sans,10" noenhanced
set output "results-divergence-form-lunarlander-p.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,3 title "LunarLander-P at 10 % (rho 0.2): COSIL, paper vs reference divergence form, 4 seeds each"
set title "lunarlander-p"
set xlabel "environment steps"
set ylabel "return"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-divergence-form-lunarlander-p.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil divergence_form=paper (4 seeds)", \
     "results-divergence-form-lunarlander-p.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#D55E00" title "cosil divergence_form=reference (4 seeds)", \
     156.955956 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     -203.444431 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
set title "lunarlander-p"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-divergence-form-lunarlander-p.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil divergence_form=paper (4 seeds)", \
     "results-divergence-form-lunarlander-p.png.dat" index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#D55E00" title "cosil divergence_form=reference (4 seeds)"
set title "lunarlander-p"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-divergence-form-lunarlander-p.png.dat" index 4 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 4 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil divergence_form=paper (4 seeds)", \
     "results-divergence-form-lunarlander-p.png.dat" index 5 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 5 using 1:2 with lines lw 2 lc rgb "#D55E00" title "cosil divergence_form=reference (4 seeds)"
unset multiplot
