// First: sends the first requests before the rest of the page's code runs (ahead.ts).
import { ahead } from './ahead';
import { mount } from 'svelte';
import App from './App.svelte';
import './app.css';

mount(App, { target: document.getElementById('app')!, props: { fetch: ahead.fetch } });
